# @package _global_
# No experiment protocol: the groups' own defaults (the default of `experiment=`; name one of this
# folder's files to run its protocol).
