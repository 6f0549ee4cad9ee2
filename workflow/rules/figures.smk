# (figures added below)
