//! End-to-end tests that start the real lfd processes on a unique iceoryx2 prefix.
