# an alias bomb: nine anchors, each nine of the one before; 800 bytes that are 9^9 strings when expanded
push:
  - when:
      rate: ['< 200', [
        &a ['< 200', '< 200', '< 200', '< 200', '< 200', '< 200', '< 200', '< 200', '< 200'],
        &b [*a, *a, *a, *a, *a, *a, *a, *a, *a],
        &c [*b, *b, *b, *b, *b, *b, *b, *b, *b],
        &d [*c, *c, *c, *c, *c, *c, *c, *c, *c],
        &e [*d, *d, *d, *d, *d, *d, *d, *d, *d],
        &f [*e, *e, *e, *e, *e, *e, *e, *e, *e],
        &g [*f, *f, *f, *f, *f, *f, *f, *f, *f],
        &h [*g, *g, *g, *g, *g, *g, *g, *g, *g],
        &i [*h, *h, *h, *h, *h, *h, *h, *h, *h]]]
    then: stuck
