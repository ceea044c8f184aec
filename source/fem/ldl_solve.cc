#include <peridsif/base/exceptions.h>

#include "ldl_solve.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>
#include <tuple>
#include <utility>

namespace peridsif::fem::internal
{
  LdlSolve::LdlSolve(const std::size_t n, const int *p, const int *i, const int *nz,
                     const double *x, const int *perm)
      : m_n(n)
  {
    // the factor, packed, and the elimination tree: the parent of column j
    // is the lowest row below the diagonal in it
    m_start.assign(n + 1, 0);
    for (std::size_t j = 0; j < n; ++j)
      {
        require(nz[j] >= 1, "LDL solve: a column of the factor has no diagonal");
        m_start[j + 1] = m_start[j] + std::uint64_t(nz[j] - 1);
      }
    m_row.resize(m_start[n]);
    m_value.resize(m_start[n]);
    m_diagonal.resize(n);
    std::vector<long> parent(n, -1);
    for (std::size_t j = 0; j < n; ++j)
      {
        require(i[p[j]] == int(j),
                "LDL solve: a column of the factor does not start at its diagonal");
        m_diagonal[j]   = x[p[j]];
        std::uint64_t k = m_start[j];
        for (int q = p[j] + 1; q < p[j] + nz[j]; ++q, ++k)
          {
            require(i[q] > int(j) && std::size_t(i[q]) < n,
                    "LDL solve: an entry above the diagonal");
            m_row[k]   = i[q];
            m_value[k] = x[q];
            parent[j]  = parent[j] < 0 ? i[q] : std::min<long>(parent[j], i[q]);
          }
      }
    // each column's rows ascending (the forward solve then finds a piece's
    // entries in top rows at the column's end)
    std::vector<std::pair<int, double>> column;
    for (std::size_t j = 0; j < n; ++j)
      {
        column.clear();
        for (std::uint64_t k = m_start[j]; k < m_start[j + 1]; ++k)
          column.emplace_back(m_row[k], m_value[k]);
        std::sort(column.begin(), column.end());
        for (std::uint64_t k = m_start[j]; k < m_start[j + 1]; ++k)
          std::tie(m_row[k], m_value[k]) = column[k - m_start[j]];
      }
    m_perm.assign(perm, perm + n);

    // subtrees: sizes, work (entries) and children
    std::vector<std::size_t>              size(n, 1);
    std::vector<double>                   work(n);
    std::vector<std::vector<std::size_t>> children(n);
    std::vector<std::size_t>              roots;
    for (std::size_t j = 0; j < n; ++j)
      work[j] = double(m_start[j + 1] - m_start[j]) + 1.;
    for (std::size_t j = 0; j < n; ++j)
      if (parent[j] >= 0)
        {
          size[parent[j]] += size[j];
          work[parent[j]] += work[j];
          children[parent[j]].push_back(j);
        }
      else
        roots.push_back(j);
    // In a postorder the subtree of j is the columns [j + 1 - size, j]: its
    // lowest column is then j + 1 - size (every column of it is <= j).
    std::vector<std::size_t> lowest(n);
    std::iota(lowest.begin(), lowest.end(), std::size_t(0));
    for (std::size_t j = 0; j < n; ++j)
      if (parent[j] >= 0)
        lowest[parent[j]] = std::min(lowest[parent[j]], lowest[j]);
    bool postordered = true;
    for (std::size_t j = 0; j < n; ++j)
      postordered = postordered && lowest[j] + size[j] == j + 1;

    // Pieces: start from the roots; split the heaviest piece into its
    // children (the piece's root joins the top) while that improves the
    // balance of two thread groups and the top stays small.
    std::vector<std::size_t> pieces = postordered ? roots : std::vector<std::size_t>();
    double                   total  = 0.; // (the subtrees' work is summed up the tree above)
    for (const std::size_t r : roots)
      total += work[r];
    double     top_work  = 0.;
    const auto groups_of = [&](std::vector<std::size_t> list, double &largest) {
      // heaviest first into the lighter group (ties: the lower root)
      std::sort(list.begin(), list.end(), [&](const std::size_t a, const std::size_t b) {
        return work[a] != work[b] ? work[a] > work[b] : a < b;
      });
      std::vector<std::vector<std::size_t>> groups(2);
      double                                sums[2] = {0., 0.};
      for (const std::size_t r : list)
        {
          const int g = sums[1] < sums[0] ? 1 : 0;
          groups[g].push_back(r);
          sums[g] += work[r];
        }
      largest = std::max(sums[0], sums[1]);
      return groups;
    };
    double largest = total;
    if (!pieces.empty())
      groups_of(pieces, largest);
    for (std::size_t round = 0; round < n && !pieces.empty(); ++round)
      {
        const auto heaviest = std::max_element(
            pieces.begin(), pieces.end(),
            [&](const std::size_t a, const std::size_t b) { return work[a] < work[b]; });
        const std::size_t r = *heaviest;
        if (children[r].empty() || largest <= 0.55 * (total - top_work))
          break;
        const double own = work[r] - std::accumulate(children[r].begin(), children[r].end(), 0.,
                                                     [&](const double s, const std::size_t c) {
                                                       return s + work[c];
                                                     });
        if (top_work + own > 0.15 * total)
          break;
        top_work += own;
        pieces.erase(heaviest);
        pieces.insert(pieces.end(), children[r].begin(), children[r].end());
        groups_of(pieces, largest);
      }
    std::sort(pieces.begin(), pieces.end());
    std::vector<std::uint8_t> in_piece(n, 0);
    for (const std::size_t r : pieces)
      {
        m_piece_begin.push_back(r + 1 - size[r]);
        m_piece_end.push_back(r + 1);
        for (std::size_t j = r + 1 - size[r]; j <= r; ++j)
          in_piece[j] = 1;
      }
    for (std::size_t j = 0; j < n; ++j)
      if (!in_piece[j])
        m_top.push_back(j);
    // a piece's column: its rows in the piece, then (from m_split[j]) those
    // in the top, whose updates are kept aside in the order of the columns
    m_split.assign(m_start.begin() + 1, m_start.end());
    m_piece_top_rows.resize(pieces.size());
    m_piece_top_products.resize(pieces.size());
    for (std::size_t q = 0; q < pieces.size(); ++q)
      {
        for (std::size_t j = m_piece_begin[q]; j < m_piece_end[q]; ++j)
          {
            m_split[j] = m_start[j];
            while (m_split[j] < m_start[j + 1] && std::size_t(m_row[m_split[j]]) < m_piece_end[q])
              ++m_split[j];
            for (std::uint64_t k = m_split[j]; k < m_start[j + 1]; ++k)
              m_piece_top_rows[q].push_back(m_row[k]);
          }
        m_piece_top_products[q].resize(m_piece_top_rows[q].size());
      }
    // the thread groups, each in increasing order of its pieces
    double     group_largest = 0.;
    const auto by_root       = groups_of(pieces, group_largest);
    m_largest_share          = pieces.empty() ? 1. : group_largest / total;
    std::vector<std::size_t> index_of(n, 0);
    for (std::size_t q = 0; q < pieces.size(); ++q)
      index_of[pieces[q]] = q;
    for (const auto &group : by_root)
      {
        std::vector<std::size_t> list;
        for (const std::size_t r : group)
          list.push_back(index_of[r]);
        std::sort(list.begin(), list.end());
        if (!list.empty())
          m_groups.push_back(list);
      }
    m_work.resize(n);
  }

  void LdlSolve::forward_piece(const std::size_t q)
  {
    // L y = b over the piece's columns; the updates of rows above the piece
    // (the top) are kept aside, in the order of m_piece_top_rows[q]
    double *__restrict w        = m_work.data();
    double *__restrict products = m_piece_top_products[q].data();
    const std::size_t end       = m_piece_end[q];
    std::size_t       t         = 0;
    const int *__restrict row      = m_row.data();
    const double *__restrict value = m_value.data();
    for (std::size_t j = m_piece_begin[q]; j < end; ++j)
      {
        const double        yj    = w[j];
        const std::uint64_t split = m_split[j], last = m_start[j + 1];
        for (std::uint64_t k = m_start[j]; k < split; ++k)
          w[row[k]] -= value[k] * yj;
        for (std::uint64_t k = split; k < last; ++k)
          products[t++] = value[k] * yj;
      }
  }

  void LdlSolve::backward_columns(const std::size_t begin, const std::size_t end)
  {
    // L^T x = y, column j from the x of its rows (all above j, done)
    // (in four partial sums, entry k into sum k mod 4: one running sum
    // waits for each add's latency)
    double *__restrict w           = m_work.data();
    const int *__restrict row      = m_row.data();
    const double *__restrict value = m_value.data();
    for (std::size_t j = end; j-- > begin;)
      {
        double              s[4] = {0., 0., 0., 0.};
        std::uint64_t       k    = m_start[j];
        const std::uint64_t last = m_start[j + 1];
        for (; k + 4 <= last; k += 4)
          for (unsigned int r = 0; r < 4; ++r)
            s[r] += value[k + r] * w[row[k + r]];
        for (unsigned int r = 0; k < last; ++k, ++r)
          s[r] += value[k] * w[row[k]];
        w[j] -= (s[0] + s[1]) + (s[2] + s[3]);
      }
  }

  void LdlSolve::solve(double *b)
  {
    const std::size_t n  = m_n;
    double *__restrict w = m_work.data();
    for (std::size_t k = 0; k < n; ++k)
      w[k] = b[m_perm[k]];
    // forward: the pieces (by thread group), their top updates in piece
    // order, then the top columns in order
    tbb::parallel_for(std::size_t(0), m_groups.size(), [&](const std::size_t g) {
      for (const std::size_t q : m_groups[g])
        forward_piece(q);
    });
    for (std::size_t q = 0; q < m_piece_top_rows.size(); ++q)
      {
        const auto &rows     = m_piece_top_rows[q];
        const auto &products = m_piece_top_products[q];
        for (std::size_t t = 0; t < rows.size(); ++t)
          w[rows[t]] -= products[t];
      }
    for (const std::size_t j : m_top)
      {
        const double yj = w[j];
        for (std::uint64_t k = m_start[j]; k < m_start[j + 1]; ++k)
          w[m_row[k]] -= m_value[k] * yj;
      }
    for (std::size_t j = 0; j < n; ++j)
      w[j] /= m_diagonal[j];
    // backward: the top columns (descending), then the pieces in parallel
    for (std::size_t t = m_top.size(); t-- > 0;)
      backward_columns(m_top[t], m_top[t] + 1);
    tbb::parallel_for(std::size_t(0), m_groups.size(), [&](const std::size_t g) {
      for (auto q = m_groups[g].rbegin(); q != m_groups[g].rend(); ++q)
        backward_columns(m_piece_begin[*q], m_piece_end[*q]);
    });
    for (std::size_t k = 0; k < n; ++k)
      b[m_perm[k]] = w[k];
  }
} // namespace peridsif::fem::internal
