"""Tables, figures and the HTML report of a campaign."""
from ngf.report.build import write_report  # noqa: F401
