import sys

from ploc.reference.tools.schemas.generate import main

sys.exit(main())
