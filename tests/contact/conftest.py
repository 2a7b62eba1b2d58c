import sys
from pathlib import Path

# make tests/contact/reference.py importable as ``reference`` under --import-mode=importlib
sys.path.insert(0, str(Path(__file__).parent))
