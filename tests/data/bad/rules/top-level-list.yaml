# a list where a mapping of skill -> rules is expected
- push
- shake
