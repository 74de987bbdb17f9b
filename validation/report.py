#!/usr/bin/env python3
"""Regenerate VALIDATION.md's tables from the committed results in validation/.

VALIDATION.md holds generated blocks between two markers:

    <!-- report: NAME -->
    ...
    <!-- end report: NAME -->

Each NAME is a function in validation/reporting/ (one module per part of
the document) that reads the folders under validation/ and returns the
block's markdown. Prose outside the blocks is written by hand;
numbers inside them come only from data.

    python3 validation/report.py            show which blocks differ
    python3 validation/report.py --write    rewrite the blocks in place
    python3 validation/report.py --check    exit 1 if a block differs (CI)
    python3 validation/report.py --figures  also redraw each finished
                                            folder's figures (discflow plot;
                                            DISCFLOW names the binary)

A study's folder is finished when it holds summary.json (validation/campaign
copies it there at the end of a run). A block whose folder is not finished
says so, so the document never shows numbers that are not in the repository.

Standard library only: CI runs it with a bare python3.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from reporting import document  # noqa: E402

if __name__ == "__main__":
    sys.exit(document.main(sys.argv, __doc__))
