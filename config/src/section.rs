//! One top-level section of the layered configuration, handed to the crate that owns it.
//!
//! lfd-config knows the layers, their names and the key paths; the owner knows its section's
//! shape (a raw serde struct with `deny_unknown_fields`), its ranges and its typed values. The
//! owner reads its raw struct with [`Section::read`], which checks every layer on its own
//! first, so an unknown key or a wrong type is reported against the layer (file, preset or
//! embedded defaults) that has it, with line and column, as the shared sections are.

use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use lfd_rt::{RealtimeSetup, WaitStrategy};
use serde::Deserialize;
use serde::de::{DeserializeOwned, DeserializeSeed, IgnoredAny, MapAccess, Visitor};

use crate::layers::Layers;
use crate::{Config, ConfigError, EMBEDDED};

/// The section `name` of a loaded [`Config`] (see [`Config::section`]).
#[derive(Debug, Clone, Copy)]
pub struct Section<'a> {
    pub(crate) name: &'static str,
    pub(crate) layers: &'a Layers,
    pub(crate) file: &'a str,
    pub(crate) base_dir: &'a Path,
}

impl Config {
    /// The top-level section `name` (`"plant"`, `"controller"`, …), for its owner to read.
    pub fn section(&self, name: &'static str) -> Section<'_> {
        Section {
            name,
            layers: &self.origins,
            file: &self.source,
            base_dir: &self.base_dir,
        }
    }
}

impl Section<'_> {
    /// The section's name, the first segment of its key paths.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The section as `T`, the layers merged key by key; `T::default()` if no layer has it.
    /// Each layer is checked alone first: an unknown key or a wrong type fails naming that
    /// layer, the key path (`plant.friction`) and, in a file, the line.
    pub fn read<T: DeserializeOwned + Default>(&self) -> Result<T, ConfigError> {
        for (layer, text) in self.layers.texts() {
            let de = toml::Deserializer::parse(text)
                .map_err(|e| crate::raw::parse_error(layer, "", text, &e))?;
            let mut track = serde_path_to_error::Track::new();
            let seed = Pick::<T> {
                name: self.name,
                out: PhantomData,
            };
            seed.deserialize(serde_path_to_error::Deserializer::new(de, &mut track))
                .map_err(|e| crate::raw::parse_error(layer, &track.path().to_string(), text, &e))?;
        }
        match self.layers.merged.get(self.name) {
            None => Ok(T::default()),
            // Every layer has the shape on its own, so their merge has it too.
            Some(v) => v
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| ConfigError::Parse {
                    file: self.file.to_owned(),
                    key: self.name.to_owned(),
                    line_col: None,
                    message: e.message().to_owned(),
                }),
        }
    }

    /// The layer (file, preset or embedded defaults) that set `key` (a full dotted path).
    pub fn origin(&self, key: &str) -> &str {
        self.layers.origin(key)
    }

    /// The user's file (or [`EMBEDDED`]).
    pub fn file(&self) -> &str {
        self.file
    }

    /// A range error for `key`, named after the layer that set it.
    pub fn invalid(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> ConfigError {
        ConfigError::invalid(self.origin(key), key, value, allowed)
    }

    /// `p` (the value of `key`) resolved against the folder of the user's file when that file
    /// set it; as written otherwise. `key` must be one of [`PATH_KEYS`], so a copy of the file
    /// made elsewhere ([`rebase_paths`]) keeps every path pointing where it did.
    pub fn path(&self, key: &str, p: &str) -> PathBuf {
        debug_assert!(
            PATH_KEYS.contains(&key),
            "{key} is not in lfd_config::PATH_KEYS"
        );
        resolve(self.layers, self.file, self.base_dir, key, p)
    }
}

/// The shared checks every owner validates its values with: each error names the key and the
/// layer that set it.
impl Section<'_> {
    /// A key the embedded defaults (`config/presets/default.toml`) always set, as read; an
    /// error naming the key if no layer has it (a defaults file that lost the key).
    pub fn required<T>(&self, key: &str, v: Option<T>) -> Result<T, ConfigError> {
        v.ok_or_else(|| {
            ConfigError::invalid(
                EMBEDDED,
                key,
                "nothing",
                "a value: config/presets/default.toml sets every key it lists, and it has lost this one",
            )
        })
    }

    /// `v` (of `key`) if finite and in [`lo`, `hi`].
    pub fn finite_in(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.invalid(key, v, format!("a finite number in [{lo}, {hi}]")))
        }
    }

    /// A required integer key within `range`, else an error naming it and what is `allowed`
    /// (the range in words, with what 0 or the unit means).
    pub fn int_in<T>(
        &self,
        key: &str,
        v: Option<T>,
        range: std::ops::RangeInclusive<T>,
        allowed: &str,
    ) -> Result<T, ConfigError>
    where
        T: PartialOrd + std::fmt::Display,
    {
        let v = self.required(key, v)?;
        if range.contains(&v) {
            Ok(v)
        } else {
            Err(self.invalid(key, v, allowed))
        }
    }

    /// A duration key in milliseconds, in [`lo_ms`, `hi_ms`], as nanoseconds.
    pub fn ms_to_ns(&self, key: &str, ms: f64, lo_ms: f64, hi_ms: f64) -> Result<u64, ConfigError> {
        Ok((self.finite_in(key, ms, lo_ms, hi_ms)? * 1e6).round() as u64)
    }

    /// A 3-vector key, each component finite within ±`bound`.
    pub fn xyz(&self, key: &str, v: [f64; 3], bound: f64) -> Result<[f64; 3], ConfigError> {
        for (i, x) in v.iter().enumerate() {
            self.finite_in(&format!("{key}[{i}]"), *x, -bound, bound)?;
        }
        Ok(v)
    }

    /// `<section>.wait`: how a real-time loop waits for its deadline.
    pub fn wait(&self, w: Option<RawWait>) -> Result<WaitStrategy, ConfigError> {
        let w = w.unwrap_or_default();
        let key = |k: &str| format!("{}.wait.{k}", self.name);
        let window_us = self.required(&key("spin_window_us"), w.spin_window_us)?;
        if window_us > 900 {
            return Err(self.invalid(
                &key("spin_window_us"),
                window_us,
                "an integer in [0, 900] µs",
            ));
        }
        match self.required(&key("strategy"), w.strategy)?.as_str() {
            "sleep" => Ok(WaitStrategy::Sleep),
            "hybrid" => Ok(WaitStrategy::Hybrid {
                spin_window_ns: u64::from(window_us) * 1000,
            }),
            "spin" => Ok(WaitStrategy::Spin),
            other => Err(self.invalid(
                &key("strategy"),
                format!("{other:?}"),
                "\"sleep\", \"hybrid\" or \"spin\"",
            )),
        }
    }

    /// `<section>.realtime`: a real-time thread's CPU, priority and memory locking.
    pub fn realtime(&self, r: Option<RawRealtime>) -> Result<RealtimeSetup, ConfigError> {
        let r = r.unwrap_or_default();
        let key = |k: &str| format!("{}.realtime.{k}", self.name);
        let cpu = match self.required(&key("cpu"), r.cpu)? {
            c if c < 0 => None,
            c if c < 1024 => Some(c as usize),
            c => {
                return Err(self.invalid(
                    &key("cpu"),
                    c,
                    "a CPU index in [0, 1023], or -1 for none",
                ));
            }
        };
        let priority = match self.required(&key("priority"), r.priority)? {
            0 => None,
            p @ 1..=99 => Some(p as i32),
            p => return Err(self.invalid(&key("priority"), p, "0 (no SCHED_FIFO) or 1–99")),
        };
        Ok(RealtimeSetup {
            cpu,
            priority,
            lock_memory: self.required(&key("lock_memory"), r.lock_memory)?,
        })
    }
}

/// `[<section>.wait]` as written: the shape every real-time process's wait shares.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWait {
    /// `sleep`, `hybrid` or `spin`.
    pub strategy: Option<String>,
    /// The hybrid wait's spin before the deadline, µs.
    pub spin_window_us: Option<u32>,
}

/// `[<section>.realtime]` as written.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRealtime {
    /// CPU to pin to; −1: none.
    pub cpu: Option<i64>,
    /// SCHED_FIFO priority; 0: none.
    pub priority: Option<i64>,
    /// `mlockall`.
    pub lock_memory: Option<bool>,
}

/// Every key whose value is a file or folder path, relative to the file that names it (read
/// with [`Section::path`], which refuses a key not listed here in debug builds).
pub const PATH_KEYS: [&str; 5] = [
    "robot.urdf",
    "client.model",
    "daemon.state_dir",
    "gateway.security.users_file",
    "gateway.security.password_file",
];

/// `table` (a configuration file's document, from `from_dir`) with every relative path of
/// [`PATH_KEYS`] made absolute against `from_dir`, so a copy of the file written elsewhere
/// (a report's `lfd.toml`, an installed unit's configuration) names the same files. A value
/// that is not a string is left for the owner to refuse; `builtin:` URDFs are not paths.
pub fn rebase_paths(table: &mut toml::Table, from_dir: &Path) {
    for key in PATH_KEYS {
        let mut parts = key.split('.').peekable();
        let mut t = &mut *table;
        while let Some(part) = parts.next() {
            if parts.peek().is_none() {
                if let Some(toml::Value::String(p)) = t.get_mut(part)
                    && !p.starts_with("builtin:")
                    && Path::new(p.as_str()).is_relative()
                {
                    *p = from_dir.join(p.as_str()).display().to_string();
                }
            } else {
                match t.get_mut(part) {
                    Some(toml::Value::Table(inner)) => t = inner,
                    _ => break,
                }
            }
        }
    }
}

/// `p` (the value of `key`) resolved against `base`, the folder of the user's `file`, when
/// that file set it; as written otherwise (absolute, or from a preset or the defaults).
pub(crate) fn resolve(layers: &Layers, file: &str, base: &Path, key: &str, p: &str) -> PathBuf {
    let p = Path::new(p);
    if p.is_absolute() || file == EMBEDDED || layers.origin(key) != file {
        p.to_owned()
    } else {
        base.join(p)
    }
}

/// Deserializes one layer's document keeping only the section `name` (the other keys are
/// the other owners' or lfd-config's to check).
struct Pick<T> {
    name: &'static str,
    out: PhantomData<T>,
}

impl<'de, T: DeserializeOwned> DeserializeSeed<'de> for Pick<T> {
    type Value = Option<T>;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Option<T>, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de, T: DeserializeOwned> Visitor<'de> for Pick<T> {
    type Value = Option<T>;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a TOML document")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Option<T>, A::Error> {
        let mut out = None;
        while let Some(key) = map.next_key::<String>()? {
            if key == self.name {
                out = Some(map.next_value::<T>()?);
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(out)
    }
}
