"""``python -m docvo.cli ...`` (as ``docvo ...``; also ``torchrun ... -m docvo.cli train ...``)."""

import sys

from docvo.cli import main

sys.exit(main())
