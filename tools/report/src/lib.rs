//! lfd's plots and report pages, shared by `lfdctl`'s commands that plot (learn, rollout, sim,
//! stats) and by its report folders (demo, soak).
//!
//! * [`svg`]: a small SVG plot writer — figures of panels with axes, ticks, legends, lines,
//!   dashed lines and scatter series.
//! * [`plot_hgrm_dir`]: the daemon's latency distributions (`.hgrm` files) as one figure.
//! * [`write_index`]: a report folder's `index.html` — the summary with units, the latency
//!   percentiles, every plot embedded, links to the data files and logs.
//! * [`format_value`]: a summary value as text with its unit, from the key's unit suffix.

mod error;
mod hgrm;
mod page;
mod summary;
pub mod svg;

pub use error::Error;
pub use hgrm::plot_hgrm_dir;
pub use page::{INDEX_FILE_NAME, write_index};
pub use summary::{format_value, summary_rows};

/// Escapes text for HTML and SVG element content and double-quoted attribute values.
pub fn escape(text: &str) -> std::borrow::Cow<'_, str> {
    quick_xml::escape::escape(text)
}
