"""The application: the command line, run folders, reproduce, bench, golden tables, diagram files."""
