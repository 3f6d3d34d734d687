//! Arguments several commands share, declared once: the configuration file and strut
//! model ([`ConfigArgs`]), with a failure set ([`ModelArgs`]), as clap value enums.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use vip_model::{StrutModel, VipConfig};

use crate::input::config::load_config;
use crate::input::failures::{FailureSpec, check_failures};

/// `--strut-model`: the strut fidelity of the plant ([`StrutModel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum StrutModelArg {
    /// Massless struts: force laws between the joints.
    #[default]
    Massless,
    /// Two-piece struts: the upper and lower parts' masses and inertias.
    TwoPiece,
}

impl From<StrutModelArg> for StrutModel {
    fn from(a: StrutModelArg) -> Self {
        match a {
            StrutModelArg::Massless => StrutModel::Massless,
            StrutModelArg::TwoPiece => StrutModel::TwoPiece,
        }
    }
}

/// A configuration file and the strut model to analyse it with.
#[derive(Debug, Clone, Args)]
pub struct ConfigArgs {
    /// Configuration file (e.g. config/vip-reference.toml).
    pub config: PathBuf,
    /// Strut fidelity.
    #[arg(long = "strut-model", value_enum, default_value_t)]
    pub strut_model: StrutModelArg,
}

impl ConfigArgs {
    /// The configuration, read and validated.
    pub fn load(&self) -> anyhow::Result<VipConfig> {
        Ok(load_config(&self.config)?)
    }

    /// The strut model.
    pub fn strut_model(&self) -> StrutModel {
        self.strut_model.into()
    }
}

/// A configuration, a strut model and a failure set present from the start.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// The configuration and strut model.
    #[command(flatten)]
    pub base: ConfigArgs,
    /// A failed strut, `KIND:STRUT[:FRACTION]` (repeatable): KIND `fractured` (eq. 2),
    /// `fractured-captive`, `stuck`, `actuator-lost`, or `stiffness-loss` / `damping-loss`
    /// with the FRACTION lost (0 < FRACTION <= 1), e.g. `stiffness-loss:2:0.5`.
    #[arg(long = "fail", value_name = "KIND:STRUT[:FRACTION]")]
    pub fail: Vec<FailureSpec>,
}

impl ModelArgs {
    /// The configuration, with the failure set checked against its struts.
    pub fn load(&self) -> anyhow::Result<VipConfig> {
        let cfg = self.base.load()?;
        check_failures(&self.fail, cfg.n_struts()).map_err(anyhow::Error::msg)?;
        Ok(cfg)
    }

    /// The strut model.
    pub fn strut_model(&self) -> StrutModel {
        self.base.strut_model()
    }
}
