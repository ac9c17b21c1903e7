from linesim.cli import main

raise SystemExit(main())
