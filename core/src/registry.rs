//! The plugin registry: entries submitted with `inventory` by plugin crates,
//! collected once, sorted by name, with duplicate names as an error.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use crate::error::{Location, RecipeError};
use crate::params::PluginParams;
use crate::plugin::{
    BuildContext, DataSource, Derivation, DynamicsModel, Segmenter, TaskFrame, TrialFormat,
};

/// Builds a configured plugin from its recipe table.
pub type BuildFn<T> = fn(&PluginParams, &BuildContext) -> Result<Box<T>, RecipeError>;

/// One registered plugin.
pub struct PluginEntry<T: ?Sized + 'static> {
    /// The name a recipe uses (`plugin = "afo"`).
    pub name: &'static str,
    /// One line for `taskframe plugins`.
    pub summary: &'static str,
    /// Its parameters: `(name, type, default, meaning)`, for the generated
    /// plugin reference.
    pub params: &'static [ParamDoc],
    /// The constructor.
    pub build: BuildFn<T>,
}

/// Documentation of one plugin parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamDoc {
    /// Key in the plugin's table.
    pub name: &'static str,
    /// TOML type (`float`, `string`, `[float; 2]`, …).
    pub ty: &'static str,
    /// Default, as TOML text, or `required`.
    pub default: &'static str,
    /// What it does.
    pub doc: &'static str,
}

impl<T: ?Sized> std::fmt::Debug for PluginEntry<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginEntry")
            .field("name", &self.name)
            .field("summary", &self.summary)
            .finish()
    }
}

/// A pipeline stage with a plugin trait.
pub trait Stage: 'static {
    /// The recipe table (`segmenter`).
    const TABLE: &'static str;
    /// The default plugin when the table is absent (`None`: required).
    const DEFAULT: Option<&'static str>;
    /// Every submitted entry, unsorted.
    fn submitted() -> Vec<&'static PluginEntry<Self>>;
    /// The registry cell.
    fn cell() -> &'static OnceLock<Registry<Self>>;
}

/// The sorted entries of one stage.
pub struct Registry<T: ?Sized + 'static> {
    entries: BTreeMap<&'static str, &'static PluginEntry<T>>,
    duplicates: Vec<&'static str>,
}

impl<T: ?Sized + Stage> Registry<T> {
    /// The registry of stage `T`, collected on first use.
    pub fn get() -> &'static Registry<T> {
        T::cell().get_or_init(|| {
            let mut entries = BTreeMap::new();
            let mut duplicates = Vec::new();
            for e in T::submitted() {
                if entries.insert(e.name, e).is_some() {
                    duplicates.push(e.name);
                }
            }
            duplicates.sort_unstable();
            duplicates.dedup();
            Registry {
                entries,
                duplicates,
            }
        })
    }

    /// Names, sorted.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.keys().copied().collect()
    }

    /// Entries, sorted by name.
    pub fn entries(&self) -> impl Iterator<Item = &'static PluginEntry<T>> + '_ {
        self.entries.values().copied()
    }

    /// Names registered more than once (an error: no silent pick).
    pub fn duplicates(&self) -> &[&'static str] {
        &self.duplicates
    }

    /// Looks up `name`; unknown and duplicate names are recipe errors.
    pub fn entry(
        &self,
        name: &str,
        at: impl FnOnce() -> Location,
    ) -> Result<&'static PluginEntry<T>, RecipeError> {
        if self.duplicates.contains(&name) {
            return Err(RecipeError::one(
                at(),
                format!(
                    "{} plugin `{name}` is registered by more than one crate; remove one of them",
                    T::TABLE
                ),
            ));
        }
        match self.entries.get(name) {
            Some(e) => Ok(e),
            None => {
                let names = self.names();
                let mut msg = format!(
                    "unknown {} plugin `{name}`; registered: {}",
                    T::TABLE,
                    if names.is_empty() {
                        "(none)".to_string()
                    } else {
                        names.join(", ")
                    }
                );
                if let Some(c) = closest(name, &names) {
                    msg.push_str(&format!(" (did you mean `{c}`?)"));
                }
                Err(RecipeError::one(at(), msg))
            }
        }
    }

    /// Builds the plugin `name` with `params`.
    pub fn build(
        &self,
        name: &str,
        params: &PluginParams,
        ctx: &BuildContext,
    ) -> Result<Box<T>, RecipeError> {
        let e = self.entry(name, || {
            params.error("plugin", "").problems.remove(0).location
        })?;
        (e.build)(params, ctx)
    }
}

/// The registered name closest to `name` by edit distance, if close.
pub fn closest<'a>(name: &str, names: &[&'a str]) -> Option<&'a str> {
    names
        .iter()
        .map(|n| (levenshtein(name, n), *n))
        .filter(|(d, n)| *d <= 2.max(n.len() / 3))
        .min()
        .map(|(_, n)| n)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Declares a stage for a plugin trait object type.
#[macro_export]
macro_rules! declare_stage {
    ($t:ty, $table:expr, $default:expr) => {
        inventory::collect!($crate::registry::PluginEntry<$t>);
        impl $crate::registry::Stage for $t {
            const TABLE: &'static str = $table;
            const DEFAULT: Option<&'static str> = $default;
            fn submitted() -> Vec<&'static $crate::registry::PluginEntry<Self>> {
                inventory::iter::<$crate::registry::PluginEntry<$t>>
                    .into_iter()
                    .collect()
            }
            fn cell() -> &'static std::sync::OnceLock<$crate::registry::Registry<Self>> {
                static CELL: std::sync::OnceLock<$crate::registry::Registry<$t>> =
                    std::sync::OnceLock::new();
                &CELL
            }
        }
    };
}

declare_stage!(dyn DataSource, "data", None);
declare_stage!(dyn TaskFrame, "task_frame", Some("given"));
declare_stage!(dyn Segmenter, "segmenter", Some("manual"));
declare_stage!(dyn DynamicsModel, "dynamics", Some("mass-spring-damper"));
declare_stage!(dyn Derivation, "derivation", Some("peternel2017"));
declare_stage!(dyn TrialFormat, "format", None);

/// A one-line listing of every stage for `taskframe plugins`: `(table,
/// entries)`, stages in pipeline order.
pub struct StageListing {
    /// The recipe table.
    pub table: &'static str,
    /// `(name, summary, params)` sorted by name.
    pub plugins: Vec<(&'static str, &'static str, &'static [ParamDoc])>,
    /// Duplicate names in this stage.
    pub duplicates: Vec<&'static str>,
}

/// Lists one stage.
pub fn listing<T: ?Sized + Stage>() -> StageListing {
    let r = Registry::<T>::get();
    StageListing {
        table: T::TABLE,
        plugins: r.entries().map(|e| (e.name, e.summary, e.params)).collect(),
        duplicates: r.duplicates().to_vec(),
    }
}

/// Hook for stages declared in other modules of core (primitive,
/// controller, robot): each appends its listing here.
pub fn all_listings() -> Vec<StageListing> {
    let mut v = vec![
        listing::<dyn DataSource>(),
        listing::<dyn TaskFrame>(),
        listing::<dyn Segmenter>(),
        listing::<dyn Derivation>(),
        listing::<dyn DynamicsModel>(),
    ];
    v.extend(crate::extra_listings());
    v.push(listing::<dyn TrialFormat>());
    v
}

/// Builds the [`TrialFormat`] `name` (no parameters): `taskframe convert
/// --to NAME`. An unknown name is an error listing the registered ones.
pub fn build_format(name: &str) -> Result<Box<dyn TrialFormat>, RecipeError> {
    let params = PluginParams::empty(&[crate::plugin::FORMAT_TABLE]);
    Registry::<dyn TrialFormat>::get().build(name, &params, &BuildContext::default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_name() {
        assert_eq!(closest("mnual", &["afo", "dtw", "manual"]), Some("manual"));
        assert_eq!(closest("zzzzzz", &["afo", "dtw", "manual"]), None);
    }
}
