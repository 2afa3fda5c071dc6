"""Trace writers for implementations outside PLOC Lab: a C++17 single header (cpp/ploc_trace.h)
and the table generator that keeps its array list equal to reference/spec/schema/trace.py.
The Python writer is ploc.reference.io.trace_writer; the Rust one is viz/egui/src/writer.rs."""
