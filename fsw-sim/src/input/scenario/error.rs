//! Why a scenario file was refused: every message names the file, the key, the value
//! (as written) and the reason, with the line and column when the key is in the file.

use std::fmt;
use std::path::PathBuf;

use crate::input::config::ConfigFileError;
use crate::input::diagnostics::TomlProblem;

/// A value of the scenario file that parsed but is refused.
#[derive(Debug, Clone)]
pub struct InvalidScenario {
    /// The scenario file.
    pub origin: String,
    /// Key path, e.g. `duration`, `failures[1].strut`, `initial.rate_deg_s[2]`.
    pub key: String,
    /// The value as written in the file (or the default taken, when absent).
    pub value: String,
    /// 1-based line of the value, if the key is in the file.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the value, if the key is in the file.
    pub column: Option<usize>,
    /// Why it is refused.
    pub reason: String,
}

impl fmt::Display for InvalidScenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.origin)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, " line {l}, column {c}:")?;
        }
        write!(f, " {} = {}: {}", self.key, self.value, self.reason)
    }
}

/// The configuration a scenario names was refused.
#[derive(Debug)]
pub struct ScenarioConfigError {
    /// The scenario file.
    pub origin: String,
    /// The `config` value as written in the scenario file.
    pub value: String,
    /// 1-based line of the `config` value.
    pub line: Option<usize>,
    /// 1-based column of the `config` value.
    pub column: Option<usize>,
    /// The resolved configuration path.
    pub config_path: PathBuf,
    /// The configuration reader's error (its message names the configuration file).
    pub error: ConfigFileError,
}

impl fmt::Display for ScenarioConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.origin)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, " line {l}, column {c}:")?;
        }
        write!(f, " config = {}: {}", self.value, self.error)
    }
}

/// Why a scenario file was refused. Every message names the file, the key, the
/// value and the reason.
#[derive(Debug)]
pub enum ScenarioError {
    /// The scenario file cannot be read.
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    Syntax(Box<TomlProblem>),
    /// Valid TOML that does not fit the schema: unknown key, missing key, wrong type.
    Schema(Box<TomlProblem>),
    /// A value is refused (range, name, failure, step).
    Invalid(Box<InvalidScenario>),
    /// The configuration file named by `config` was refused.
    Config(Box<ScenarioConfigError>),
}

impl ScenarioError {
    /// The scenario file the error is about.
    pub fn origin(&self) -> &str {
        match self {
            ScenarioError::Io { path, .. } => path,
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => &p.origin,
            ScenarioError::Invalid(i) => &i.origin,
            ScenarioError::Config(c) => &c.origin,
        }
    }

    /// The key path of the scenario file to fix, if known.
    pub fn key(&self) -> Option<String> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => p.key.clone(),
            ScenarioError::Invalid(i) => Some(i.key.clone()),
            ScenarioError::Config(_) => Some("config".to_owned()),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Io { path, source } => write!(f, "{path}: cannot read the scenario file: {source}"),
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => write!(f, "{p}"),
            ScenarioError::Invalid(i) => write!(f, "{i}"),
            ScenarioError::Config(c) => write!(f, "{c}"),
        }
    }
}

/// Every message already carries its cause, so no source is chained (a chain
/// printer would repeat it); the causes stay reachable through the fields.
impl std::error::Error for ScenarioError {}
