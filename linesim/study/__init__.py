"""What-if sweeps and replications on Dask.

``load_study(path)`` reads and checks a study file; ``run_study(study, out)`` runs what is
missing (Dask local cluster by default, ``scheduler=`` for an existing one, or
``executor="serial"``), stores every run and returns the statistics; the HTML study report
is written by :func:`linesim.study.report.write_study_report`.
"""

from linesim.study.design import (
    RunSpec as RunSpec,
)
from linesim.study.design import (
    Scenario as Scenario,
)
from linesim.study.design import (
    Study as Study,
)
from linesim.study.design import (
    kpi_value as kpi_value,
)
from linesim.study.design import (
    load_study as load_study,
)
from linesim.study.design import (
    replication_seeds as replication_seeds,
)
from linesim.study.execute import StudyResult as StudyResult
from linesim.study.execute import collect as collect
from linesim.study.execute import run_one as run_one
from linesim.study.execute import run_study as run_study
from linesim.study.stats import paired_differences as paired_differences
from linesim.study.stats import summarize as summarize
from linesim.study.stats import t_interval as t_interval

__all__ = ["RunSpec", "Scenario", "Study", "StudyResult", "collect", "kpi_value", "load_study",
           "paired_differences", "replication_seeds", "run_one", "run_study", "summarize",
           "t_interval"]
