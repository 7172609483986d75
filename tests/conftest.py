import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# derive/ is development-time code run from the checkout (python -m derive); make it importable here
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
