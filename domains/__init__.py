"""The domain library, shipped inside the installed package as `cpsdsl.domains`: every
`NAME.cpsd` here is found by `use NAME` after the scenario's own folders and CPSDSL_PATH."""
