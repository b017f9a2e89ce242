"""Analysis of a track: receptance, EN 15461 decay rate, bands, Bloch waves, results, plots."""
