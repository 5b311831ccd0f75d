"""The paper's analysis of stored runs: the points of its figures (:mod:`.points`), its
claims (:mod:`.claims`) and statements (:mod:`.statements`), their replication
probabilities (:mod:`.replication`, :mod:`.pooled`) and tests of two shares
(:mod:`.significance`)."""
