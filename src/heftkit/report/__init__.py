"""Reports of a sweep: the paper's Table I (:mod:`~heftkit.report.table`), the issue's
targets (:mod:`~heftkit.report.targets`), the figures (:mod:`~heftkit.report.figures`,
matplotlib imported on first use) and the writer that puts them in a sweep's folder
(:mod:`~heftkit.report.writer`).
"""
