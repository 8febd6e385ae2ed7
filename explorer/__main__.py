"""``python -m eigenfoil.explorer`` runs the ``eigenfoil`` command line."""
from eigenfoil.explorer.cli import main

raise SystemExit(main())
