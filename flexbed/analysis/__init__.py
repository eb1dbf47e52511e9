"""Analysis: stability criteria, identification, run diagnosis."""
