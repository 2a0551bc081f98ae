utcell_module(utcell_hw DIR hw DEPS Threads::Threads)
