"""The thesis as data and as quirks: the numbers it publishes (:mod:`.published`) and every quirk of its appendix
code (:mod:`.quirks`, behind ``--thesis``).  Imports only :mod:`taperarm.core`: the physics layers call it,
never the reverse."""
