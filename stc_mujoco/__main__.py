from stc_mujoco.cli import main

raise SystemExit(main())
