"""The neural force manifold (paper Sec. IV-B): the network and its checkpoint (:mod:`.model`), training
(:mod:`.train`), evaluation (:mod:`.evaluate`)."""
