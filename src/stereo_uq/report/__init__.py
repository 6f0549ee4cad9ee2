"""Layer 8, report: labels, number formats, plotting and its style file, LaTeX tables, the setup table, the chapter,
illustrations and the real-data tables."""
