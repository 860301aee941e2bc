//! Controllers (in progress).
