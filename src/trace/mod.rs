//! Writers for the history of one run: an MCAP trace for Foxglove ([`McapRecorder`]) and a CSV
//! table ([`CsvRecorder`]). Both implement
//! [`Recorder`](crate::physics::recorder::Recorder); [`Tee`] sends one run to several.

mod csv;
mod error;
mod mcap;
mod state;
mod tee;

pub use self::csv::{history_fields, CsvRecorder, CSV_HEADER, HISTORY_FIELD_COUNT};
pub use self::error::TraceError;
pub use self::mcap::{
    McapRecorder, RunInfo, ACCELEROMETER_TOPIC, CASE_METADATA, EVENTS_TOPIC, MICROG_TOPIC,
    RUN_METADATA, STATE_TOPIC,
};
pub use self::state::{
    crawl_fields, state_field_names, state_fields, CRAWL_FIELD_COUNT, STATE_FIELD_COUNT,
};
pub use self::tee::Tee;
