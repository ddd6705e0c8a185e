pvsim_test(core types)
pvsim_test(core errors)
