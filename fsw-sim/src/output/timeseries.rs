//! `timeseries.csv`: its columns, defined once here ([`Column`], [`columns`]), the writer
//! the run loop hands its rows to ([`TimeseriesWriter`], a [`RowSink`]) and the reader
//! the figures use ([`Timeseries`]), both through the `csv` crate.
//!
//! Numbers are written in ryu's shortest round-trip form, with an exponent where that
//! is shorter (`1e-19`, not nineteen zeros); NaN and the infinities as `NaN`, `inf`,
//! `-inf`, which Rust's `f64` parser reads back. The fields are formatted here rather
//! than by csv's serde serializer so that the format is stated, not inherited.

use std::fs::File;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use vip_model::consts::NUM_CMGS;

use crate::run::{Row, RowSink};

/// Name of the time-series file in a run directory.
pub const TIMESERIES_FILE: &str = "timeseries.csv";

/// Axis letters of the vector columns (bus frame).
const AXES: [&str; 3] = ["x", "y", "z"];

/// One column of `timeseries.csv`: its name and which number of a [`Row`] it holds.
/// Axes are 0..3 (x, y, z); struts and gimbals are numbered from 1, as in their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// `time_s`.
    Time,
    /// `att_err_{x,y,z}_deg`: [`Row::att_err_deg`].
    AttitudeError(usize),
    /// `rate_{x,y,z}_rad_s`: [`Row::rate_rad_s`].
    Rate(usize),
    /// `up_d{x,y,z}_m`: [`Row::up_offset_m`].
    UpOffset(usize),
    /// `up_r{x,y,z}_rad`: [`Row::up_rotation_rad`].
    UpRotation(usize),
    /// `strut{i}_length_m`: [`Row::strut_length_m`].
    StrutLength(usize),
    /// `strut{i}_force_n`: [`Row::strut_force_n`].
    StrutForce(usize),
    /// `gimbal{j}_angle_rad`: [`Row::gimbal_angle_rad`].
    GimbalAngle(usize),
    /// `gimbal{j}_rate_rad_s`: [`Row::gimbal_rate_rad_s`].
    GimbalRate(usize),
    /// `bus_torque_{x,y,z}_nm`: [`Row::bus_torque_nm`].
    BusTorque(usize),
    /// `bus_force_{x,y,z}_n`: [`Row::bus_force_n`].
    BusForce(usize),
    /// `rotor_band_torque_rms_nm`: [`Row::rotor_band_torque_rms_nm`].
    RotorBandTorqueRms,
    /// `rate_jitter_rad_s`: [`Row::rate_jitter_rad_s`].
    RateJitter,
}

impl Column {
    /// The three axes of a vector column, x, y, z.
    pub fn xyz(of: fn(usize) -> Column) -> [Column; 3] {
        [of(0), of(1), of(2)]
    }

    /// The header name.
    pub fn name(self) -> String {
        let axis = |k: usize| AXES.get(k).copied().unwrap_or("?");
        match self {
            Column::Time => "time_s".into(),
            Column::AttitudeError(k) => format!("att_err_{}_deg", axis(k)),
            Column::Rate(k) => format!("rate_{}_rad_s", axis(k)),
            Column::UpOffset(k) => format!("up_d{}_m", axis(k)),
            Column::UpRotation(k) => format!("up_r{}_rad", axis(k)),
            Column::StrutLength(i) => format!("strut{i}_length_m"),
            Column::StrutForce(i) => format!("strut{i}_force_n"),
            Column::GimbalAngle(j) => format!("gimbal{j}_angle_rad"),
            Column::GimbalRate(j) => format!("gimbal{j}_rate_rad_s"),
            Column::BusTorque(k) => format!("bus_torque_{}_nm", axis(k)),
            Column::BusForce(k) => format!("bus_force_{}_n", axis(k)),
            Column::RotorBandTorqueRms => "rotor_band_torque_rms_nm".into(),
            Column::RateJitter => "rate_jitter_rad_s".into(),
        }
    }

    /// This column's number of `row` (NaN for an index the row does not have).
    pub fn value(self, row: &Row) -> f64 {
        let at = |a: &[f64], k: usize| a.get(k).copied().unwrap_or(f64::NAN);
        // Struts and gimbals are numbered from 1.
        let at1 = |a: &[f64], i: usize| i.checked_sub(1).map_or(f64::NAN, |k| at(a, k));
        match self {
            Column::Time => row.time_s,
            Column::AttitudeError(k) => at(&row.att_err_deg, k),
            Column::Rate(k) => at(&row.rate_rad_s, k),
            Column::UpOffset(k) => at(&row.up_offset_m, k),
            Column::UpRotation(k) => at(&row.up_rotation_rad, k),
            Column::StrutLength(i) => at1(&row.strut_length_m, i),
            Column::StrutForce(i) => at1(&row.strut_force_n, i),
            Column::GimbalAngle(j) => at1(&row.gimbal_angle_rad, j),
            Column::GimbalRate(j) => at1(&row.gimbal_rate_rad_s, j),
            Column::BusTorque(k) => at(&row.bus_torque_nm, k),
            Column::BusForce(k) => at(&row.bus_force_n, k),
            Column::RotorBandTorqueRms => row.rotor_band_torque_rms_nm,
            Column::RateJitter => row.rate_jitter_rad_s,
        }
    }
}

/// The columns of a run with `n_struts` struts, in file order.
pub fn columns(n_struts: usize) -> Vec<Column> {
    let mut c = vec![Column::Time];
    for of in [Column::AttitudeError, Column::Rate, Column::UpOffset, Column::UpRotation] {
        c.extend(Column::xyz(of));
    }
    for i in 1..=n_struts {
        c.extend([Column::StrutLength(i), Column::StrutForce(i)]);
    }
    for j in 1..=NUM_CMGS {
        c.extend([Column::GimbalAngle(j), Column::GimbalRate(j)]);
    }
    c.extend(Column::xyz(Column::BusTorque));
    c.extend(Column::xyz(Column::BusForce));
    c.extend([Column::RotorBandTorqueRms, Column::RateJitter]);
    c
}

/// Writes `dir/timeseries.csv`: the [`RowSink`] of a run into a directory. The
/// directory and the file are created when the run begins (after its set-up).
pub struct TimeseriesWriter {
    path: PathBuf,
    columns: Vec<Column>,
    csv: Option<csv::Writer<File>>,
}

impl TimeseriesWriter {
    /// A writer of `dir/timeseries.csv`.
    pub fn new(dir: &Path) -> Self {
        Self { path: dir.join(TIMESERIES_FILE), columns: Vec::new(), csv: None }
    }
}

impl RowSink for TimeseriesWriter {
    fn begin(&mut self, n_struts: usize) -> Result<()> {
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let file = File::create(&self.path).with_context(|| format!("creating {}", self.path.display()))?;
        let mut csv = csv::WriterBuilder::new().terminator(csv::Terminator::Any(b'\n')).from_writer(file);
        self.columns = columns(n_struts);
        csv.write_record(self.columns.iter().map(|c| c.name())).with_context(|| format!("writing {}", self.path.display()))?;
        self.csv = Some(csv);
        Ok(())
    }

    fn row(&mut self, row: &Row) -> Result<()> {
        let Self { path, columns, csv } = self;
        let csv = csv.as_mut().ok_or_else(|| anyhow!("{}: a row before the header", path.display()))?;
        let mut buf = ryu::Buffer::new();
        columns
            .iter()
            .try_for_each(|c| csv.write_field(buf.format(c.value(row))))
            .and_then(|()| csv.write_record(None::<&[u8]>))
            .with_context(|| format!("writing {}", path.display()))
    }

    fn end(&mut self) -> Result<()> {
        let Self { path, csv, .. } = self;
        let csv = csv.as_mut().ok_or_else(|| anyhow!("{}: ended before the header", path.display()))?;
        csv.flush().with_context(|| format!("writing {}", path.display()))
    }
}

/// The 1-based line a record of `text` is on. csv positions a record at the start of the
/// empty lines it skipped before it; those are counted here.
fn record_line(text: &str, record: &csv::StringRecord) -> u64 {
    let Some(pos) = record.position() else { return 0 };
    let from = usize::try_from(pos.byte()).unwrap_or(usize::MAX);
    let skipped =
        text.get(from..).map_or(0, |rest| rest.bytes().take_while(|b| matches!(b, b'\r' | b'\n')).filter(|b| *b == b'\n').count());
    pos.line() + skipped as u64
}

/// A time series read back, column by column.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timeseries {
    /// Column names, in file order.
    pub names: Vec<String>,
    /// One vector per column (same order as `names`), all of the same length.
    pub columns: Vec<Vec<f64>>,
}

impl Timeseries {
    /// Reads a CSV file (one header row, comma-separated f64 values; `NaN` and `inf` allowed).
    ///
    /// Errors name the file, and for a bad row its line number and column.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse_csv(&text, &path.display().to_string())
    }

    /// Parses CSV text; `origin` (usually the file name) starts every error message.
    ///
    /// Blank lines are skipped and fields trimmed; a row with fewer or more fields than the
    /// header, or a field that is not a number, is an error naming `origin`, the 1-based line
    /// number and the column.
    pub fn parse_csv(text: &str, origin: &str) -> Result<Self> {
        let mut reader = csv::ReaderBuilder::new().flexible(true).trim(csv::Trim::All).from_reader(text.as_bytes());
        let header = reader.headers().with_context(|| format!("{origin}: cannot read the header row"))?;
        if header.iter().all(str::is_empty) {
            bail!("{origin}: line 1: the header row is empty (expected the column names)");
        }
        let mut names: Vec<String> = Vec::new();
        for (k, name) in header.iter().enumerate() {
            if name.is_empty() {
                bail!("{origin}: line 1, column {}: empty column name in the header", k + 1);
            }
            if names.iter().any(|n| n == name) {
                bail!("{origin}: line 1, column {}: duplicate column name `{name}`", k + 1);
            }
            names.push(name.to_string());
        }
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        let mut record = csv::StringRecord::new();
        while reader.read_record(&mut record).with_context(|| format!("{origin}: cannot read a row"))? {
            // A line of blanks only.
            if record.len() == 1 && record[0].is_empty() {
                continue;
            }
            Self::push_record(&mut columns, &names, &record, origin, record_line(text, &record))?;
        }
        Ok(Self { names, columns })
    }

    fn push_record(columns: &mut [Vec<f64>], names: &[String], record: &csv::StringRecord, origin: &str, line: u64) -> Result<()> {
        if record.len() < names.len() {
            bail!(
                "{origin}: line {line}: the row has {} values but the header has {} columns (first missing: column {} `{}`)",
                record.len(),
                names.len(),
                record.len() + 1,
                names[record.len()]
            );
        }
        if record.len() > names.len() {
            bail!("{origin}: line {line}: the row has {} values but the header has only {} columns", record.len(), names.len());
        }
        for (k, (field, column)) in record.iter().zip(columns.iter_mut()).enumerate() {
            let value: f64 = field
                .parse()
                .with_context(|| format!("{origin}: line {line}, column {} `{}`: cannot parse {field:?} as a number", k + 1, names[k]))?;
            column.push(value);
        }
        Ok(())
    }

    /// The column called `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| n == name).map(|i| self.columns[i].as_slice())
    }

    /// The column called `name`, or an error naming it.
    pub fn require(&self, name: &str) -> Result<&[f64]> {
        self.column(name).ok_or_else(|| anyhow!("the time series has no column `{name}`"))
    }

    /// The column `c`, or an error naming it.
    pub fn get(&self, c: Column) -> Result<&[f64]> {
        self.require(&c.name())
    }

    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The `time_s` column.
    pub fn time(&self) -> Result<&[f64]> {
        self.get(Column::Time)
    }

    /// Number of struts: the largest `n` such that `strut1_force_n` .. `strut{n}_force_n` all exist.
    pub fn strut_count(&self) -> usize {
        (1..).take_while(|i| self.column(&Column::StrutForce(*i).name()).is_some()).count()
    }

    /// Row-wise Euclidean norm of the columns (NaN where any component is NaN).
    pub fn norm(&self, of: &[Column]) -> Result<Vec<f64>> {
        let cols = of.iter().map(|c| self.get(*c)).collect::<Result<Vec<_>>>()?;
        Ok((0..self.rows()).map(|r| cols.iter().map(|c| c[r] * c[r]).sum::<f64>().sqrt()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_reports_line_and_column() {
        let err = Timeseries::parse_csv("a,b\n1,2\n3,x\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("f.csv: line 3, column 2 `b`"), "{err}");
        let err = Timeseries::parse_csv("a,b\n1,2\n\n3\n", "f.csv").unwrap_err().to_string();
        assert!(err.contains("line 4") && err.contains("`b`"), "{err}");
        let ts = Timeseries::parse_csv("\u{feff}a, b\r\n1,NaN\r\n2,inf\r\n", "f.csv").unwrap();
        assert_eq!(ts.names, ["a", "b"]);
        assert_eq!(ts.rows(), 2);
        assert!(ts.column("b").unwrap()[0].is_nan());
        assert!(Timeseries::parse_csv("", "f.csv").is_err());
    }

    /// The writer's bytes: the header from [`columns`], shortest round-trip numbers,
    /// non-finite ones as Rust prints them; read back to the same numbers.
    #[test]
    fn writes_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("vip-timeseries-{}", std::process::id()));
        let mut row = Row {
            time_s: 0.5,
            att_err_deg: [1e-19, -0.25, f64::NAN],
            rate_rad_s: [f64::INFINITY, f64::NEG_INFINITY, 3.0],
            up_offset_m: [1.0 / 3.0, 0.0, -0.0],
            up_rotation_rad: [1e21, 123456.789, 2.5e-7],
            n_struts: 2,
            strut_length_m: [0.35; vip_model::consts::MAX_STRUTS],
            strut_force_n: [-12.0; vip_model::consts::MAX_STRUTS],
            gimbal_angle_rad: [0.1; NUM_CMGS],
            gimbal_rate_rad_s: [0.0; NUM_CMGS],
            bus_torque_nm: [1.0, 2.0, 3.0],
            bus_force_n: [4.0, 5.0, 6.0],
            rotor_band_torque_rms_nm: 0.006,
            rate_jitter_rad_s: 4e-6,
        };
        let mut w = TimeseriesWriter::new(&dir);
        w.begin(2).unwrap();
        w.row(&row).unwrap();
        row.time_s = 1.0;
        w.row(&row).unwrap();
        w.end().unwrap();
        let text = std::fs::read_to_string(dir.join(TIMESERIES_FILE)).unwrap();
        let mut lines = text.lines();
        let names: Vec<String> = columns(2).iter().map(|c| c.name()).collect();
        assert_eq!(lines.next().unwrap(), names.join(","));
        assert!(
            lines
                .next()
                .unwrap()
                .starts_with("0.5,1e-19,-0.25,NaN,inf,-inf,3.0,0.3333333333333333,0.0,-0.0,1e21,123456.789,2.5e-7,0.35,-12.0,")
        );
        assert!(text.ends_with(",0.006,4e-6\n"), "{text}");
        let ts = Timeseries::read_csv(&dir.join(TIMESERIES_FILE)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(ts.names, names);
        assert_eq!(ts.time().unwrap(), [0.5, 1.0]);
        assert_eq!(ts.strut_count(), 2);
        for c in columns(2) {
            let (written, read) = (c.value(&row), ts.get(c).unwrap()[1]);
            assert!(written.to_bits() == read.to_bits() || (written.is_nan() && read.is_nan()), "{}", c.name());
        }
    }

    /// The column list as `fsw-sim run` has always written it.
    #[test]
    fn column_names() {
        let names: Vec<String> = columns(6).iter().map(|c| c.name()).collect();
        assert_eq!(names.len(), 13 + 12 + 8 + 8);
        assert_eq!(
            names[..8],
            ["time_s", "att_err_x_deg", "att_err_y_deg", "att_err_z_deg", "rate_x_rad_s", "rate_y_rad_s", "rate_z_rad_s", "up_dx_m"]
        );
        assert_eq!(names[12..15], ["up_rz_rad", "strut1_length_m", "strut1_force_n"]);
        assert_eq!(names[25..27], ["gimbal1_angle_rad", "gimbal1_rate_rad_s"]);
        assert_eq!(
            names[33..],
            [
                "bus_torque_x_nm",
                "bus_torque_y_nm",
                "bus_torque_z_nm",
                "bus_force_x_n",
                "bus_force_y_n",
                "bus_force_z_n",
                "rotor_band_torque_rms_nm",
                "rate_jitter_rad_s"
            ]
        );
    }
}
