# static is true or false
push:
  - when: {target.static: "== maybe"}
    then: stuck
