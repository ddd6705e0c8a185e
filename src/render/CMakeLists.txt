pvsim_stage(render DEPS pvsim_world PkgConfig::OSMESA Threads::Threads)
# The image must not depend on the machine: the PSF's and the luma's AVX-512 code (psf.cc, which
# may use FMA) must round as the baseline's does, so no multiply-add is ever fused.
target_compile_options(pvsim_render PRIVATE -ffp-contract=off)
