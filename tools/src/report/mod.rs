//! HTML report of the end-to-end demo.
