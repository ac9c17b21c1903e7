"""Report figures (matplotlib) and the HTML report."""
