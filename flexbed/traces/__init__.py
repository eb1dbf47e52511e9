"""Trace I/O: recording, the Rerun layer, replay, figures, golden data, run dirs."""
