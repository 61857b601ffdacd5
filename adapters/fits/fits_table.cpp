#include "adapters/fits/fits_table.hpp"

#include <fitsio.h>

#include <system_error>

#include "adapters/fits/cfitsio_library.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters {

namespace {

using detail::FitsHandle;
using detail::throw_fits;

std::optional<long long> integer_key(FitsHandle& fits, const char* key) {
  LONGLONG value = 0;
  int status = 0;
  fits.api->read_key(fits.file, TLONGLONG, key, &value, nullptr, &status);
  if (status != 0) return std::nullopt;  // absent (KEY_NO_EXIST) or not an integer
  return static_cast<long long>(value);
}

}  // namespace

std::vector<std::vector<double>> read_fits_table(const std::filesystem::path& path,
                                                 std::span<const std::string> required,
                                                 std::span<const std::string> optional,
                                                 FitsTableRead& info) {
  const std::string name = path.string();
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) throw InputError(name + ": no such file");
  FitsHandle fits(name);
  int status = 0;
  if (fits.api->open_file(&fits.file, name.c_str(), READONLY, &status) != 0) {
    fits.file = nullptr;
    throw_fits(name, "cannot open as FITS", status);
  }
  const std::optional<long long> primary_w = integer_key(fits, "IMAGEW");
  const std::optional<long long> primary_h = integer_key(fits, "IMAGEH");
  int type = 0;
  if (fits.api->move_abs_hdu(fits.file, 2, &type, &status) != 0) {
    throw_fits(name, "no table extension (HDU 2)", status);
  }
  if (type != BINARY_TBL) throw InputError(name + ": HDU 2 is not a binary table");
  long rows = 0;
  if (fits.api->get_num_rows(fits.file, &rows, &status) != 0) {
    throw_fits(name, "cannot read the number of rows", status);
  }
  info.rows = rows;
  info.image_width_px = integer_key(fits, "IMAGEW");
  info.image_height_px = integer_key(fits, "IMAGEH");
  if (!info.image_width_px) info.image_width_px = primary_w;
  if (!info.image_height_px) info.image_height_px = primary_h;

  std::vector<std::vector<double>> out;
  auto read_column = [&](const std::string& column, bool must) {
    int number = 0;
    std::string templ = column;
    if (fits.api->get_colnum(fits.file, CASEINSEN, templ.data(), &number, &status) != 0) {
      if (!must) {
        status = 0;
        out.emplace_back();
        return;
      }
      throw_fits(name, "no column " + column + " in the binary table", status);
    }
    std::vector<double> values(static_cast<std::size_t>(rows));
    double null_value = 0.0;
    int any_null = 0;
    if (rows > 0 && fits.api->read_col(fits.file, TDOUBLE, number, 1, 1, rows, &null_value,
                                       values.data(), &any_null, &status) != 0) {
      throw_fits(name, "cannot read column " + column + " as numbers", status);
    }
    out.push_back(std::move(values));
  };
  for (const std::string& c : required) read_column(c, true);
  for (const std::string& c : optional) read_column(c, false);
  return out;
}

void write_fits_table(const std::filesystem::path& path, std::span<const FitsTableColumn> columns,
                      std::span<const FitsKeyword> keywords) {
  const std::string name = path.string();
  const std::size_t rows = columns.empty() ? 0 : columns.front().values.size();
  for (const FitsTableColumn& c : columns) {
    if (c.values.size() != rows) {
      throw InputError(name + ": column " + c.name + " has " + std::to_string(c.values.size()) +
                       " rows, the first one " + std::to_string(rows));
    }
  }
  detail::write_fits_file(path, [&](FitsHandle& fits, const std::string& file) {
    int status = 0;
    std::vector<std::string> types, forms, units;
    for (const FitsTableColumn& c : columns) {
      types.push_back(c.name);
      forms.push_back(c.integer ? "K" : "D");
      units.push_back(c.unit);
    }
    std::vector<char*> type_p, form_p, unit_p;
    for (std::size_t i = 0; i < columns.size(); ++i) {
      type_p.push_back(types[i].data());
      form_p.push_back(forms[i].data());
      unit_p.push_back(units[i].data());
    }
    // An empty primary HDU (cfitsio writes it before the first extension), then the table.
    if (fits.api->create_tbl(fits.file, BINARY_TBL, static_cast<LONGLONG>(rows),
                             static_cast<int>(columns.size()), type_p.data(), form_p.data(),
                             unit_p.data(), nullptr, &status) != 0) {
      throw_fits(file, "cannot create the binary table", status);
    }
    detail::write_keywords(fits, file, keywords);
    for (std::size_t i = 0; i < columns.size() && rows > 0; ++i) {
      std::vector<double> values = columns[i].values;
      if (fits.api->write_col(fits.file, TDOUBLE, static_cast<int>(i + 1), 1, 1,
                              static_cast<LONGLONG>(rows), values.data(), &status) != 0) {
        throw_fits(file, "cannot write column " + columns[i].name, status);
      }
    }
  });
}

}  // namespace startrack::adapters
