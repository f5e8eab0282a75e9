//! Typed TOML configuration for every lfd process: raw serde structs, validation with key paths, embedded defaults.
