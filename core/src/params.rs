//! Typed plugin parameters parsed straight from the recipe text, so that an
//! unknown key or a wrong type is reported with its line.
//!
//! A plugin's parameter struct is an ordinary `#[serde(deny_unknown_fields)]`
//! struct with defaults. [`PluginParams::parse`] deserialises it from the
//! recipe's own TOML text (not from an already parsed table), navigating to
//! the plugin's table and skipping its `plugin` key; the TOML parser then
//! attaches the span of the offending key or value to any error.

use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::de::{self, DeserializeOwned, DeserializeSeed, IgnoredAny, MapAccess, Visitor};

use crate::error::{Location, RecipeError};

/// The recipe text and where it came from.
#[derive(Debug, Clone)]
pub struct RecipeSource {
    /// The recipe file.
    pub path: PathBuf,
    /// Its text.
    pub text: Arc<str>,
}

impl RecipeSource {
    /// A source from text (for tests and embedded recipes).
    pub fn new(path: impl Into<PathBuf>, text: impl Into<Arc<str>>) -> Self {
        RecipeSource {
            path: path.into(),
            text: text.into(),
        }
    }

    /// 1-based line of a byte offset.
    pub fn line_of(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Converts a TOML error into a recipe error at `path` with its line.
    pub fn toml_error(&self, key_path: &str, err: &toml::de::Error) -> RecipeError {
        let mut loc = Location::file(&self.path);
        if let Some(span) = err.span() {
            loc = loc.line(self.line_of(span.start));
        }
        if !key_path.is_empty() {
            loc = loc.key(key_path);
        }
        let msg = err.message().trim().to_string();
        RecipeError::one(loc, msg)
    }
}

/// The parameters of one configured plugin: its table in the recipe.
#[derive(Debug, Clone)]
pub struct PluginParams {
    /// Path of the table in the recipe, e.g. `["segmenter"]`.
    pub table_path: Vec<String>,
    /// The recipe, or `None` for a plugin built with all defaults.
    pub source: Option<RecipeSource>,
    /// The table's keys other than `plugin`, already parsed (for plugins
    /// that need to look at raw values; prefer [`PluginParams::parse`]).
    pub table: toml::Table,
}

impl PluginParams {
    /// Parameters that are all defaults (no table in the recipe).
    pub fn empty(table_path: &[&str]) -> Self {
        PluginParams {
            table_path: table_path.iter().map(|s| s.to_string()).collect(),
            source: None,
            table: toml::Table::new(),
        }
    }

    /// The dotted table path (`segmenter`).
    pub fn key_path(&self) -> String {
        self.table_path.join(".")
    }

    /// The recipe file, for messages.
    pub fn file(&self) -> &Path {
        self.source
            .as_ref()
            .map(|s| s.path.as_path())
            .unwrap_or(Path::new("<defaults>"))
    }

    /// Deserialises the plugin's typed parameters; errors name the file, the
    /// table and the line of the offending key or value.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, RecipeError> {
        let Some(source) = &self.source else {
            return T::deserialize(de::value::MapDeserializer::<
                std::iter::Empty<(String, String)>,
                de::value::Error,
            >::new(std::iter::empty()))
            .map_err(|e| RecipeError::one(Location::file("<defaults>"), e.to_string()));
        };
        let seed = PathSeed::<T> {
            path: &self.table_path,
            _t: PhantomData,
        };
        let de = toml::Deserializer::parse(&source.text)
            .map_err(|e| source.toml_error(&self.key_path(), &e))?;
        match seed.deserialize(de) {
            Ok(Some(v)) => Ok(v),
            Ok(None) => T::deserialize(de::value::MapDeserializer::<
                std::iter::Empty<(String, String)>,
                de::value::Error,
            >::new(std::iter::empty()))
            .map_err(|e| RecipeError::one(Location::file(&source.path), e.to_string())),
            Err(e) => Err(source.toml_error(&self.key_path(), &e)),
        }
    }

    /// A recipe error located at this plugin's table.
    pub fn error(&self, key: &str, message: impl Into<String>) -> RecipeError {
        let mut loc = Location::file(self.file()).key(if key.is_empty() {
            self.key_path()
        } else {
            format!("{}.{}", self.key_path(), key)
        });
        if let Some(src) = &self.source {
            if let Some(line) = find_key_line(&src.text, &self.table_path, key) {
                loc = loc.line(line);
            }
        }
        RecipeError::one(loc, message)
    }
}

/// Best-effort line of `key` inside table `path` of a TOML text (used for
/// semantic errors found after parsing, e.g. a value out of range).
pub fn find_key_line(text: &str, path: &[String], key: &str) -> Option<usize> {
    let header = format!("[{}]", path.join("."));
    let mut in_table = path.is_empty();
    let mut header_line = None;
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.starts_with('[') {
            in_table = l.split('#').next().map(str::trim) == Some(header.as_str());
            if in_table {
                header_line = Some(i + 1);
            }
            continue;
        }
        if in_table && !key.is_empty() {
            if let Some((k, _)) = l.split_once('=') {
                if k.trim().trim_matches('"') == key {
                    return Some(i + 1);
                }
            }
        }
    }
    header_line
}

struct PathSeed<'a, T> {
    path: &'a [String],
    _t: PhantomData<T>,
}

impl<'de, T: DeserializeOwned> DeserializeSeed<'de> for PathSeed<'_, T> {
    type Value = Option<T>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        if self.path.is_empty() {
            return T::deserialize(FilterPlugin(d)).map(Some);
        }
        d.deserialize_map(PathVisitor {
            path: self.path,
            _t: PhantomData,
        })
    }
}

struct PathVisitor<'a, T> {
    path: &'a [String],
    _t: PhantomData<T>,
}

impl<'de, T: DeserializeOwned> Visitor<'de> for PathVisitor<'_, T> {
    type Value = Option<T>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a table")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = None;
        while let Some(k) = map.next_key::<String>()? {
            if k == self.path[0] {
                out = map.next_value_seed(PathSeed::<T> {
                    path: &self.path[1..],
                    _t: PhantomData,
                })?;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(out)
    }
}

/// A deserializer wrapper that hides the `plugin` key of a table from the
/// plugin's own parameter struct.
struct FilterPlugin<D>(D);

impl<'de, D: de::Deserializer<'de>> de::Deserializer<'de> for FilterPlugin<D> {
    type Error = D::Error;
    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_any(FilterVisitor(v))
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, D::Error> {
        self.0.deserialize_struct(name, fields, FilterVisitor(v))
    }
    fn deserialize_map<V: Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
        self.0.deserialize_map(FilterVisitor(v))
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct enum identifier ignored_any
    }
}

struct FilterVisitor<V>(V);

impl<'de, V: Visitor<'de>> Visitor<'de> for FilterVisitor<V> {
    type Value = V::Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        self.0.expecting(f)
    }
    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        self.0.visit_map(FilterMap(map))
    }
}

struct FilterMap<A>(A);

impl<'de, A: MapAccess<'de>> MapAccess<'de> for FilterMap<A> {
    type Error = A::Error;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        let mut seed = Some(seed);
        loop {
            let s = seed.take().expect("seed used once per key");
            match self.0.next_key_seed(KeySkip(s))? {
                None => return Ok(None),
                Some(KeyOr::Key(k)) => return Ok(Some(k)),
                Some(KeyOr::Skipped(s)) => {
                    self.0.next_value::<IgnoredAny>()?;
                    seed = Some(s);
                }
            }
        }
    }
    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, A::Error> {
        self.0.next_value_seed(seed)
    }
}

enum KeyOr<K, S> {
    Key(K),
    Skipped(S),
}

struct KeySkip<S>(S);

impl<'de, S: DeserializeSeed<'de>> DeserializeSeed<'de> for KeySkip<S> {
    type Value = KeyOr<S::Value, S>;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let key = String::deserialize(d)?;
        if key == "plugin" {
            Ok(KeyOr::Skipped(self.0))
        } else {
            use de::IntoDeserializer;
            self.0.deserialize(key.into_deserializer()).map(KeyOr::Key)
        }
    }
}

use serde::Deserialize;

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct P {
        gain: f64,
        name: String,
    }
    impl Default for P {
        fn default() -> Self {
            P {
                gain: 1.0,
                name: "a".into(),
            }
        }
    }

    fn params(text: &str) -> PluginParams {
        PluginParams {
            table_path: vec!["segmenter".into()],
            source: Some(RecipeSource::new("r.toml", text)),
            table: toml::Table::new(),
        }
    }

    #[test]
    fn parses_and_skips_plugin_key() {
        let p: P = params("[data]\nplugin='x'\n[segmenter]\nplugin = \"afo\"\ngain = 2.0\n")
            .parse()
            .unwrap();
        assert_eq!(p.gain, 2.0);
        assert_eq!(p.name, "a");
    }

    #[test]
    fn unknown_key_has_its_line() {
        let e = params("[data]\nplugin='x'\n[segmenter]\nplugin = \"afo\"\n\ngian = 2.0\n")
            .parse::<P>()
            .unwrap_err();
        let p = &e.problems[0];
        assert_eq!(p.location.line, Some(6), "{e}");
        assert!(p.message.contains("gian"), "{e}");
        assert_eq!(p.location.key.as_deref(), Some("segmenter"));
    }

    #[test]
    fn wrong_type_has_its_line() {
        let e = params("[segmenter]\nplugin = \"afo\"\ngain = \"fast\"\n")
            .parse::<P>()
            .unwrap_err();
        assert_eq!(e.problems[0].location.line, Some(3), "{e}");
    }

    #[test]
    fn missing_table_gives_defaults() {
        let p: P = params("[data]\nplugin='x'\n").parse().unwrap();
        assert_eq!(p, P::default());
        let p: P = PluginParams::empty(&["segmenter"]).parse().unwrap();
        assert_eq!(p, P::default());
    }
}
