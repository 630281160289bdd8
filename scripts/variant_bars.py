"""The command line of agents.cli.variant_bars: PPO on the variants beside the analytic agents."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from agents.cli.variant_bars import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
