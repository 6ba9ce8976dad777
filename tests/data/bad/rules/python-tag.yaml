# a Python object tag: never constructed
push: !!python/object/apply:os.system ['echo pwned']
