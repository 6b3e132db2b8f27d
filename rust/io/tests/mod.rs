//! Tests that need the writer and the reader together: round trips, damaged logs, recovery.

mod reader;
mod writer;
