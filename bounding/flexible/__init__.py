"""The flexible body model of the paper's Secs. II-III (Fig. 1(b), eqs. 1-30): the closed form of the
small-amplitude approximation (approx), the shooting functions of its hybrid orbit (shooting, flight), the
initial guesses (anchors), the periodic orbit (orbit) and its families in k_t (family)."""
