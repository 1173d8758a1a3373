threads: -1
