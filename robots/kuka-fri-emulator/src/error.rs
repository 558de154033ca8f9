//! The emulator's own errors, for `taskframe fri-emulator RECIPE`: each
//! becomes core's `Error::Stage { stage: "fri-emulator" }` with this error
//! as its `source`, so the printed text is `fri-emulator: <this error>`.

use taskframe_core::Error;

/// Why an emulator did not start or stopped with an error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EmulatorError {
    /// `--duration` that is not a positive number of seconds.
    #[error("the duration must be a positive number of seconds")]
    Duration,
    /// The emulator could not be set up (socket, F/T sensor, parameters);
    /// the text says what and where.
    #[error("{0}")]
    Setup(String),
    /// The emulator stopped on an error during the session (its report's
    /// `error`).
    #[error("{0}")]
    Session(String),
}

impl From<EmulatorError> for Error {
    /// `fri-emulator: <error>`, with the [`EmulatorError`] kept as the source.
    fn from(e: EmulatorError) -> Self {
        Error::caused("fri-emulator", e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_text_and_the_typed_source() {
        let e: Error = EmulatorError::Duration.into();
        assert_eq!(
            e.to_string(),
            "fri-emulator: the duration must be a positive number of seconds"
        );
        let src = std::error::Error::source(&e).expect("kept");
        assert_eq!(src.downcast_ref(), Some(&EmulatorError::Duration));
    }
}
