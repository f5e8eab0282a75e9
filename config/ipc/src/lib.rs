//! The IPC contract between lfd processes: repr(C) zero-copy messages, their version, and the iceoryx2 service names.
