# @package _global_
# the base case of study pf_parameters: mode 4, gamma0 9, K 1.8, undercooling 1 (the
# experiment sets them); every other case changes one of them
