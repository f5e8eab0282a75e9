//! One top-level section of the layered configuration, handed to the crate that owns it.
//!
//! lfd-config knows the layers, their names and the key paths; the owner knows its section's
//! shape (a raw serde struct with `deny_unknown_fields`), its ranges and its typed values. The
//! owner reads its raw struct with [`Section::read`], which checks every layer on its own
//! first, so an unknown key or a wrong type is reported against the layer (file, preset or
//! embedded defaults) that has it, with line and column, as the shared sections are.

use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use serde::de::{DeserializeOwned, DeserializeSeed, IgnoredAny, MapAccess, Visitor};

use crate::layers::Layers;
use crate::{Config, ConfigError, EMBEDDED};

/// The section `name` of a loaded [`Config`] (see [`Config::section`]).
#[derive(Debug, Clone, Copy)]
pub struct Section<'a> {
    name: &'static str,
    layers: &'a Layers,
    file: &'a str,
    base_dir: &'a Path,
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
    /// set it; as written otherwise.
    pub fn path(&self, key: &str, p: &str) -> PathBuf {
        resolve(self.layers, self.file, self.base_dir, key, p)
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
