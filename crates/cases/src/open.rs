//! The rule every front end follows for a `case` argument (the CLI's `--case`, the Python
//! binding's `case=`): a built-in case name, or else a path to a case TOML.

use std::path::Path;

use crate::{Case, CaseError, builtin};

/// Why [`open`] found no case.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// Neither a built-in name nor an existing file.
    #[error("unknown case '{name}': not a built-in case (valid: {}) and no such file", valid.join(", "))]
    NotFound {
        /// What was asked for.
        name: String,
        /// The built-in names.
        valid: Vec<String>,
    },
    /// The file exists but could not be read.
    #[error("reading '{path}'")]
    Read {
        /// The file.
        path: String,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a valid case.
    #[error(transparent)]
    Case(#[from] CaseError),
}

/// The case `name` names: a built-in case if there is one by that name (a file of the same name
/// is ignored, so the built-ins mean the same everywhere), else the case file at that path.
pub fn open(name: impl AsRef<Path>) -> Result<Case, OpenError> {
    let path = name.as_ref();
    let text_name = path.to_string_lossy();
    if builtin::source(&text_name).is_some() {
        return Ok(builtin::case(&text_name)?);
    }
    if !path.exists() {
        return Err(OpenError::NotFound {
            name: path.display().to_string(),
            valid: builtin::names().map(str::to_owned).collect(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| OpenError::Read {
        path: path.display().to_string(),
        source,
    })?;
    Ok(Case::parse(&text, &path.display().to_string())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_builtin_name_a_file_and_a_missing_name() {
        assert_eq!(open("kundur-omib").unwrap().case.name, "kundur-omib");
        let dir = std::env::temp_dir().join(format!("cases-open-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("mine.toml");
        std::fs::write(&file, builtin::source("kundur-omib").unwrap()).unwrap();
        assert_eq!(open(&file).unwrap().case.name, "kundur-omib");
        let err = open(dir.join("nope.toml")).unwrap_err().to_string();
        assert!(
            err.contains("nope.toml") && err.contains("mis-reduced"),
            "{err}"
        );
        std::fs::write(&file, "[case]\nnam = 1\n").unwrap();
        let err = open(&file).unwrap_err().to_string();
        assert!(err.contains("mine.toml"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
