"""The sections of the reproduce report (one module each), the report document and the report-folder comparison
(``python -m taperarm.study.report.compare A B``)."""
