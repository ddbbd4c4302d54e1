from granimpact.cli import main

raise SystemExit(main())
