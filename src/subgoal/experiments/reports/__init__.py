"""What is read back from finished runs and studies: tables, study reports, curves and pictures."""
