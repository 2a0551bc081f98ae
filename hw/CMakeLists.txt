utcell_module(utcell_hw DIR hw DEPS utcell_engine Threads::Threads)
