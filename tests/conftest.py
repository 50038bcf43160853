import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

# tests/data holds saved generated sources (tests/test_bitwise.py): text to compare, not modules
collect_ignore_glob = ["data/*"]
