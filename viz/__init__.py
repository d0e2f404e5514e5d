"""Everything a person looks at (figures, Rerun layouts). The simulation core never imports it."""
