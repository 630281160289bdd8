"""The command line of agents.cli.seed_example (installed as ``minjerk-seed-example``)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from agents.cli.seed_example import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
