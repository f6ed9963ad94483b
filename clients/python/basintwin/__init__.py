"""BasinTwin from Python: submit crest/trough pairs, wait for them, fetch time series and
harmonic decompositions as numpy arrays, upload measured records (docs/python.md).

    import basintwin
    with basintwin.Client("127.0.0.1:50051") as client:
        pair = client.submit_pair("F14")
        client.wait(pair, progress=lambda b: print(b.state, b.progress))
        parts = client.decomposition_series(pair, channels="surge")
        parts["time"], parts["surge.odd"], parts["surge.even_sub"]

The gRPC code generated from proto/basintwin/v1 lives in the build tree
(``<build>/python/basintwin/v1``); it joins this package through the path extension below,
so ``PYTHONPATH=<build>/python:clients/python`` is all an import needs.
"""

from pkgutil import extend_path

# Let basintwin.v1 (generated, in the build tree) sit beside these hand-written modules.
__path__ = extend_path(__path__, __name__)

from basintwin.errors import BasinTwinError, field_of, fields_of  # noqa: E402
from basintwin.records import (  # noqa: E402
    BATCH_KINDS, FINAL_STATES, RUN_STATES, Batch, Calibration, CalibrationProgress, Case,
    CaseValidation, Channel, Comparison, Decomposition, Run, Spectrum, Submission, Upload,
    summary_dict)
from basintwin.series import Series, read_csv, to_dataframe, unit_of, write_csv  # noqa: E402
from basintwin.client import (  # noqa: E402
    DEFAULT_SERVER, FOUR_PHASES, PAIR_PHASES, Client, inline_csv_records)

__version__ = "0.1.0"

__all__ = [
    "Client", "BasinTwinError", "field_of", "fields_of",
    "Run", "Batch", "Case", "CaseValidation", "Channel", "Comparison", "Decomposition",
    "Spectrum", "Calibration", "CalibrationProgress",
    "Submission", "Upload", "Series", "summary_dict", "inline_csv_records",
    "RUN_STATES", "FINAL_STATES", "BATCH_KINDS", "DEFAULT_SERVER", "PAIR_PHASES", "FOUR_PHASES",
    "read_csv", "write_csv", "to_dataframe", "unit_of",
]
