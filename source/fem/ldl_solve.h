#pragma once
/**
 * @file ldl_solve.h
 * Solves with a sparse LDL^T factor on two threads (the FEM module's; not
 * installed).
 *
 * A dynamic FEM run factorises its matrix once and back-substitutes at every
 * step; those solves were most of a run, on one core. The factor's
 * elimination tree (nested dissection, postordered) splits into independent
 * subtrees below a top part (the separators): the forward solve runs the
 * subtrees' columns in parallel, keeping their updates of the top rows
 * aside, then adds those in a fixed order and solves the top; the backward
 * solve does the top first and then the subtrees in parallel. The pieces and
 * the order of every sum depend on the factor only: the result is the same
 * for any number of threads (one thread runs the pieces one after another).
 */
#include <cstddef>
#include <cstdint>
#include <vector>

namespace peridsif::fem::internal
{
  class LdlSolve
  {
  public:
    /**
     * Take a simplicial LDL^T factor of P A P^T in CHOLMOD's column layout:
     * column j holds @p nz[j] entries from @p p[j] on, the diagonal D_jj
     * first, then L_ij for rows i > j; @p perm[k] is the row of A that is
     * row k of P A P^T. The columns must be in a postorder of the tree (as
     * CHOLMOD's analysis leaves them). Copies what it needs.
     */
    LdlSolve(std::size_t n, const int *p, const int *i, const int *nz, const double *x,
             const int *perm);

    /// Overwrite @p b (n values) with A^-1 b.
    void solve(double *b);

    std::size_t n_pieces() const { return m_piece_begin.size(); }
    /// The share of the factor's entries in the largest thread group.
    double largest_share() const { return m_largest_share; }

  private:
    void forward_piece(std::size_t piece);
    void backward_columns(std::size_t begin, std::size_t end);

    std::size_t m_n = 0;
    // the factor, packed: column j's off-diagonal rows and values in
    // [m_start[j], m_start[j + 1]), its D_jj in m_diagonal[j]
    std::vector<std::uint64_t> m_start;
    std::vector<int>           m_row;
    std::vector<double>        m_value, m_diagonal;
    std::vector<int>           m_perm;
    // pieces: subtrees as column ranges [begin, end), in increasing order;
    // the rows of their columns' entries in top rows, in the order of the
    // forward solve, and where those entries start in each column (rows
    // ascending)
    std::vector<std::size_t>              m_piece_begin, m_piece_end;
    std::vector<std::vector<int>>         m_piece_top_rows;
    std::vector<std::vector<double>>      m_piece_top_products;
    std::vector<std::uint64_t>            m_split;
    std::vector<std::vector<std::size_t>> m_groups; // pieces per thread
    std::vector<std::size_t>              m_top;    // the other columns, ascending
    std::vector<double>                   m_work;
    double                                  m_largest_share = 1.;
  };
} // namespace peridsif::fem::internal
