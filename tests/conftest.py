import sys
from pathlib import Path

# the tests' own independent reference solutions (tests/elastica.py)
sys.path.insert(0, str(Path(__file__).parent))
