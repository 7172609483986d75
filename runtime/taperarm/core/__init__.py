"""The foundation every layer may use: errors, the value limits, atomic files, progress lines, the process pool,
the data files and the compile cache.  Imports nothing else of taperarm."""
