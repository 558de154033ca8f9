//! The command line's own errors: what the binary itself refuses or fails
//! at, outside the stages' crates. Each becomes core's `Error::Stage` (its
//! stage named by [`CliError::stage`]) with this error as its `source`, so
//! the printed text is `<stage>: <this error>` and the `caused by:` lines
//! of an underlying I/O or TOML error survive.

use std::path::PathBuf;

use taskframe_core::Error;

/// An error of a `taskframe` subcommand.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// `taskframe record` on a recipe without a robot.
    #[error("{}: `taskframe record` needs a [robot] table with {names}", recipe.display())]
    NoRobot {
        /// The recipe.
        recipe: PathBuf,
        /// The robot plugins with a recorder, as `plugin = "name"` joined
        /// by `or`.
        names: String,
    },
    /// The robot connection was lost during `taskframe record`.
    /// (The recorder's text: why, and what was kept.)
    #[error("{0}")]
    ConnectionLost(String),
    /// A `--sweep` argument that does not parse (the text names it).
    #[error("{0}")]
    Sweep(String),
    /// Plugin names registered twice in one table.
    #[error("{table} plugin name(s) registered more than once: {names}")]
    DuplicatePlugins {
        /// The recipe table (`segmenter`, ...).
        table: String,
        /// The names, comma-separated.
        names: String,
    },
    /// `taskframe convert --to NAME` with a format that is not registered
    /// (the registry's message lists the registered ones).
    #[error("--to: {0}")]
    UnknownFormat(String),
    /// `taskframe convert` on a directory no other format recognises.
    #[error("{}: not a trial directory of a format other than `{to}` (tried: {tried}); expected a trial.toml (with a [bag] table for a bag trial)", input.display())]
    UnknownInput {
        /// The input directory.
        input: PathBuf,
        /// `--to`.
        to: String,
        /// The formats tried.
        tried: String,
    },
    /// A run that ended in a safe stop or a robot fault (its output kept).
    #[error("{0}")]
    RunFailed(String),
}

impl CliError {
    /// The stage named in the printed error (`record`, `sweep`, `registry`,
    /// `run`).
    pub fn stage(&self) -> &'static str {
        match self {
            CliError::Sweep(_) => "sweep",
            CliError::DuplicatePlugins { .. } => "registry",
            CliError::RunFailed(_) => "run",
            CliError::UnknownInput { .. } | CliError::UnknownFormat(_) => "convert",
            _ => "record",
        }
    }
}

impl From<CliError> for Error {
    /// `<stage>: <error>`, with the [`CliError`] kept as the source.
    fn from(e: CliError) -> Self {
        Error::caused(e.stage(), e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use taskframe_core::error::chain_lines;

    #[test]
    fn a_convert_error_keeps_its_typed_source() {
        let e: Error = CliError::UnknownFormat("unknown format plugin `x`".into()).into();
        assert_eq!(
            chain_lines(&e),
            ["error: convert: --to: unknown format plugin `x`"]
        );
        let src = std::error::Error::source(&e).expect("kept");
        assert!(matches!(
            src.downcast_ref::<CliError>(),
            Some(CliError::UnknownFormat(_))
        ));
    }

    #[test]
    fn each_error_names_its_stage() {
        let e: Error = CliError::Sweep("--sweep \"x\": expected name=from:to:step".into()).into();
        assert_eq!(
            e.to_string(),
            "sweep: --sweep \"x\": expected name=from:to:step"
        );
        let e: Error = CliError::DuplicatePlugins {
            table: "segmenter".into(),
            names: "afo".into(),
        }
        .into();
        assert_eq!(
            e.to_string(),
            "registry: segmenter plugin name(s) registered more than once: afo"
        );
        let e: Error = CliError::ConnectionLost("connection lost (timeout)".into()).into();
        assert_eq!(e.to_string(), "record: connection lost (timeout)");
    }
}
