//! The replay log in the state directory: `replay.lfdlog` for this run, earlier runs rotated to
//! `replay.1.lfdlog` … `replay.<kept>.lfdlog`.
//!
//! The supervisor thread drains the loop's replay channel into blocks and writes them here; the
//! loop thread never touches the file. A block reaches the kernel at least once a second (a
//! crash or SIGKILL loses at most that), and the last one is synced on a clean stop. Past the
//! size bound recording stops rather than rotating within a run: a replay must start from the
//! core's first input.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use lfd_loop::replay::{BlockEncoder, LOG_FILE_NAME, LogEntry, LogHeader, encode_header};

/// Blocks are flushed when they reach this size (and at least once a second).
const BLOCK_BYTES: usize = 64 << 10;

/// Writes one run's replay log, of a core for an `N`-joint arm.
pub struct ReplayRecorder<const N: usize> {
    file: File,
    path: PathBuf,
    blocks: BlockEncoder,
    written_bytes: u64,
    max_bytes: u64,
    /// Entries not written because the size bound was reached.
    pub dropped_at_bound: u64,
}

/// Shifts `replay.lfdlog` → `replay.1.lfdlog` → … keeping `kept` earlier logs.
fn rotate(dir: &Path, kept: u32) -> io::Result<()> {
    let name = |i: u32| {
        if i == 0 {
            dir.join(LOG_FILE_NAME)
        } else {
            dir.join(format!("replay.{i}.lfdlog"))
        }
    };
    let oldest = name(kept);
    if kept == 0 || oldest.exists() {
        match std::fs::remove_file(&oldest) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    for i in (0..kept).rev() {
        let from = name(i);
        if from.exists() {
            std::fs::rename(&from, name(i + 1))?;
        }
    }
    Ok(())
}

impl<const N: usize> ReplayRecorder<N> {
    /// Rotates the earlier logs and starts `dir/replay.lfdlog` with `header`.
    pub fn create(
        dir: &Path,
        header: &LogHeader<N>,
        max_bytes: u64,
        kept: u32,
    ) -> io::Result<Self> {
        crate::report::create_private_dir(dir)?;
        rotate(dir, kept)?;
        let path = dir.join(LOG_FILE_NAME);
        let mut file = crate::report::create_private_file(&path)?;
        let head = encode_header(header);
        file.write_all(&head)?;
        Ok(ReplayRecorder {
            file,
            path,
            blocks: BlockEncoder::default(),
            written_bytes: head.len() as u64,
            max_bytes,
            dropped_at_bound: 0,
        })
    }

    /// Where it writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Adds an entry; writes a block once enough has gathered.
    pub fn push(&mut self, entry: &LogEntry<N>) -> io::Result<()> {
        if self.written_bytes + self.blocks.pending_bytes() as u64 >= self.max_bytes {
            self.dropped_at_bound += 1;
            return Ok(());
        }
        self.blocks.push(entry);
        if self.blocks.pending_bytes() >= BLOCK_BYTES {
            self.write_block()?;
        }
        Ok(())
    }

    fn write_block(&mut self) -> io::Result<()> {
        let block = self.blocks.take_block();
        if !block.is_empty() {
            self.file.write_all(&block)?;
            self.written_bytes += block.len() as u64;
        }
        Ok(())
    }

    /// Writes what has gathered (the periodic flush: visible to readers, survives a crash of
    /// this process).
    pub fn flush(&mut self) -> io::Result<()> {
        self.write_block()
    }

    /// Writes what has gathered and waits for the disk (on exit).
    pub fn sync(&mut self) -> io::Result<()> {
        self.write_block()?;
        self.file.sync_data()
    }
}
