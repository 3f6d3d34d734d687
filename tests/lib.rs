//! Shared helpers of the workspace's validation (`val_*`) and regression tests.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use vip_model::{PlantState, VipConfig};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Loads a configuration shipped in `config/`.
pub fn load(name: &str) -> VipConfig {
    let path = workspace_root().join("config").join(name);
    match fsw_sim::config::load_config(&path) {
        Ok(c) => c,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// The six-strut reference configuration.
pub fn reference() -> VipConfig {
    load("vip-reference.toml")
}

/// The eight-strut configuration.
pub fn octostrut() -> VipConfig {
    load("vip-octostrut.toml")
}

/// `cfg` with no damping, no joint friction (a conservative system).
pub fn without_dissipation(mut cfg: VipConfig) -> VipConfig {
    for s in cfg.struts.iter_mut() {
        s.params.damping_n_s_m = 0.0;
        s.params.spherical_joint_friction_nms = 0.0;
        s.params.universal_joint_friction_nms = 0.0;
        s.params.end_stop_damping_n_s_m = 0.0;
    }
    cfg
}

/// The reference state with the up platform displaced by 1 mm and turned by 1 mrad,
/// both along the unit diagonal (every mode excited).
pub fn disturbed(reference: &PlantState) -> PlantState {
    let mut s = *reference;
    let diag = Vector3::new(1.0, 1.0, 1.0).normalize();
    s.up.position_m += diag * 1e-3;
    s.up.attitude = (s.up.unit_attitude() * UnitQuaternion::from_scaled_axis(diag * 1e-3)).into_inner();
    s
}
