# included by in.pairs_cutoffradius
# included: the atom ids of each pair
compute         ${pid} all property/local patom1 patom2 cutoff radius
