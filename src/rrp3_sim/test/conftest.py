"""rrp3_sim's tests: the shared checks in fixtures/ are importable by name."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / 'fixtures'))
