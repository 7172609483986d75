import os

# Single-threaded BLAS: the dense reference solves of 182x182 systems thrash with OpenBLAS threads on
# this 2-core machine; set before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# derive/ is development-time code run from the checkout (python -m derive); make it importable here
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
