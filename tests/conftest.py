import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


try:  # property tests draw the same examples on every machine: CI repeats what ran here
    # (MULTILIFT_HYPOTHESIS_RANDOM=1 explores new examples instead).
    import os

    from hypothesis import settings

    settings.register_profile("multilift", derandomize=not os.environ.get("MULTILIFT_HYPOTHESIS_RANDOM"))
    settings.load_profile("multilift")
except ImportError:  # pragma: no cover - hypothesis is in the dev extra
    pass
