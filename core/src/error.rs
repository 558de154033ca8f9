//! Errors of the core crate.
//!
//! Every error a user can cause names the file and the line or key at fault,
//! and says what was expected (recording-format.md, recipe.md).

use std::path::PathBuf;

/// Where in a file a problem is: a line (1-based), a key path, or both.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// Key path (`segmenter.signal`) or column name, where known.
    pub key: Option<String>,
}

impl Location {
    /// A location in `file` with neither line nor key.
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Location {
            file: file.into(),
            line: None,
            key: None,
        }
    }
    /// Sets the line.
    pub fn line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }
    /// Sets the key.
    pub fn key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(key) = &self.key {
            write!(f, " (`{key}`)")?;
        }
        Ok(())
    }
}

/// One problem in a recipe: where, and what was expected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecipeProblem {
    /// Where the problem is.
    pub location: Location,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl std::fmt::Display for RecipeProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.location, self.message)
    }
}

/// A recipe that does not start, with every problem found in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecipeError {
    /// All problems, in the order of the file.
    pub problems: Vec<RecipeProblem>,
}

impl RecipeError {
    /// A recipe error with one problem.
    pub fn one(location: Location, message: impl Into<String>) -> Self {
        RecipeError {
            problems: vec![RecipeProblem {
                location,
                message: message.into(),
            }],
        }
    }
}

impl std::fmt::Display for RecipeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.problems.len();
        if n == 1 {
            write!(f, "recipe error: {}", self.problems[0])
        } else {
            writeln!(f, "recipe has {n} errors:")?;
            for (i, p) in self.problems.iter().enumerate() {
                if i + 1 < n {
                    writeln!(f, "  {p}")?;
                } else {
                    write!(f, "  {p}")?;
                }
            }
            Ok(())
        }
    }
}

impl std::error::Error for RecipeError {}

/// Errors of the taskframe pipeline.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A recipe that does not start.
    #[error(transparent)]
    Recipe(#[from] RecipeError),
    /// Bad recorded data: the file, the line or key, and what was expected.
    #[error("{location}: {message}")]
    Data {
        /// Where the problem is.
        location: Location,
        /// What is wrong and what was expected.
        message: String,
    },
    /// An I/O error on a named file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A stage could not do its work on valid input (for example fewer than
    /// two segments); the message says which stage and why.
    #[error("{stage}: {message}")]
    Stage {
        /// The stage (`segmenter`, `derivation`, ...).
        stage: String,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// A data error at `location`.
    pub fn data(location: Location, message: impl Into<String>) -> Self {
        Error::Data {
            location,
            message: message.into(),
        }
    }
    /// A stage error.
    pub fn stage(stage: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Stage {
            stage: stage.into(),
            message: message.into(),
        }
    }
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result with the core [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
