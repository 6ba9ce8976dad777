# YAML does not indent with tabs
push:
	- then: stuck
