pvsim_stage(render DEPS pvsim_world PkgConfig::OSMESA Threads::Threads)
