import sys
from pathlib import Path

# Make tests/reference_models.py importable as a plain module.
sys.path.insert(0, str(Path(__file__).resolve().parent))
