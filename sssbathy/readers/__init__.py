"""Reader stages: survey files to canonical swaths."""
